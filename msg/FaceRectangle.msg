# The minimum-area rectangle enclosing a face's inliers, in the camera frame.
geometry_msgs/Point center         # crossing of the two axes (key point 5)
geometry_msgs/Vector3 axis_u       # unit, along the longer side
geometry_msgs/Vector3 axis_v       # unit, along the shorter side (axis_u x axis_v = normal)
geometry_msgs/Vector3 normal       # unit, towards the camera
float32 extent_u                   # side lengths (m)
float32 extent_v
geometry_msgs/Point[5] key_points  # +u end, -u end, +v end, -v end, centre
geometry_msgs/Point[4] corners     # counter-clockwise seen from the camera
float32 fill_ratio                 # share of the rectangle covered by inliers (0-1)
uint32 n_inliers
float32 rms_residual
bool[4] edge_visible               # sides +u, -u, +v, -v are real box edges (not the image border / occlusion)
