std_msgs/Header header             # = the cloud's header
SegmentFaces[] objects             # one per segment, in the same order
