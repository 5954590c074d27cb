std_msgs/Header header             # = the cloud's header
uint32 cloud_width                 # size of the cloud the indices refer to
uint32 cloud_height
SegmentFaces[] objects             # one per segment, in the same order
