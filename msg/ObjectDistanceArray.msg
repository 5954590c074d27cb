# BoxDepth's result for one frame: one entry per input detection, in order.
std_msgs/Header header           # = the input cloud's header
ObjectDistance[] objects
