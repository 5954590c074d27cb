# Distance of one detected object, estimated from the organized cloud (BoxDepth, doc/box_depth.md).
uint16 id                        # Detection.id
string class_name
float32 score                    # detector confidence
geometry_msgs/Point position     # centroid of the points used (camera frame of the header, m)
float32 distance                 # range sqrt(x^2+y^2+z^2) (m): mean of the nearest points (paper), median of the layer (robust); 0 when not valid
uint32 n_points                  # points used
float32 spread                   # standard deviation of their ranges (m)
string method                    # "robust_mask", "robust_box" or "paper"
string status                    # "ok", "clipped", "mask_size_mismatch", "mask_empty" (valid, flagged);
                                 # "outside_image", "zero_size", "no_valid_points" (no estimate)
bool valid                       # a distance was estimated
float32 clearance                # this class's alert clearance (m); 0 = no alert configured for the class
