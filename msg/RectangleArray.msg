std_msgs/Header header             # = the cloud's header
ObjectRectangles[] objects
