# The minimum-area rectangle enclosing a face's inliers, in the camera frame (AxisSearch).
geometry_msgs/Point center         # crossing of the two axes (key point 5)
geometry_msgs/Vector3 axis_u       # unit, along the longer side
geometry_msgs/Vector3 axis_v       # unit, normal x axis_u
geometry_msgs/Vector3 normal       # unit, towards the camera
float32 extent_u                   # side lengths along axis_u and axis_v (m), extent_u >= extent_v
float32 extent_v
geometry_msgs/Point[5] key_points  # the paper's 5 key points: +u end, -u end, +v end, -v end, centre
geometry_msgs/Point[4] corners     # +u+v, -u+v, -u-v, +u-v: counter-clockwise seen from the camera
# What lies beyond a side (side_bound), as in Cuboid.msg
uint8 BOUND_EDGE=1                 # a true edge: background farther behind, the box ends here
uint8 BOUND_FOLD=2                 # the box's neighbouring face goes on from here: the box ends here
uint8 BOUND_OCCLUDED=3             # something nearer hides what lies beyond: the box may go on behind it
uint8 BOUND_BORDER=4               # cut by the image border: the box may go on outside the image
uint8[4] side_bound                # per side +u, -u, +v, -v: BOUND_*
bool[4] side_cut                   # side +u, -u, +v, -v is cut (BOUND_OCCLUDED or BOUND_BORDER): not the box edge
uint32[4] side_support             # boundary pixels supporting each side
float32 edge_rms                   # RMS distance of those pixels to their sides (m)
float32 fill_ratio                 # share of the rectangle covered by the inliers (0-1)
uint32 n_inliers
float32 plane_rms                  # RMS distance of the inliers to the plane (m)
float32 pixel_size_m               # footprint of one pixel at the centre's depth (m)
string status                      # "" when usable; else why the rectangle is degenerate
