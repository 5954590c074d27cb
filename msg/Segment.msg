# The points of one instance, as organized indices into the frame's cloud (never a copy of it).
uint16 id                          # Detection.id / label value
string class_name
float32 score
uint32[] indices                   # v * width + u of the valid points kept after erosion and depth gating
float32 depth                      # the instance's dominant depth (m, camera z)
uint32 mask_pixels                 # pixels of the mask before erosion
bool touches_border                # the mask touches the image border: the object is probably cut
string status                      # "" when usable; else why the segment is empty
