# The points of one instance, as organized indices into the frame's cloud (never a copy of it).
uint16 id                          # Detection.id / label value
string class_name
float32 score
uint32[] indices                   # v * width + u of the valid points kept after erosion and depth gating
                                   # (every 2nd row and column of masks >= 10000 px: MaskCrop ~stride)
float32 dominant_depth             # the instance's dominant depth (m, camera z)
float32 depth_min                  # z range kept by the depth gate (m)
float32 depth_max
uint32 mask_pixels                 # pixels of the mask before erosion
uint32 gated_points                # valid points dropped by the depth gate
sensor_msgs/RegionOfInterest roi   # bounding box of the mask
bool[4] touches_border             # mask reaches the image border: left, top, right, bottom
string status                      # "" when usable; else why the segment is empty
