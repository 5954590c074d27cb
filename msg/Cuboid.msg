# A box (enclosure) with its 6-DoF pose. Box frame: origin at the centre, axes along the
# catalog dimensions [x, y, z]; of its symmetric equivalents the canonical one of doc/cuboid_fitting.md.
uint16 id                          # instance id (label value) it was fitted from
string class_name
float32 score                      # detector score
geometry_msgs/PoseWithCovariance pose   # box centre in header.frame_id; covariance row-major (x y z rx ry rz)
geometry_msgs/Vector3 dimensions   # [x, y, z] in metres (catalog, or measured sides when unknown)

# Fit quality (0 where it does not apply, e.g. for ground truth)
string face                        # visible faces by outward normal in the box frame, e.g. "-y" or "-y,+x"; "measured" when unknown
uint8 faces_used                   # planes that constrained the pose (1-3)
bool partial                       # the face was cut by the image border or occluded
bool ambiguous                     # another face or orientation fits the measured sides nearly as well (whole fits)
float32 face_margin                # that margin: difference of the two hypotheses' worst relative side mismatch
bool dimensions_known              # false: class not in the catalog, only the face was measured
float32 dimension_error            # max |measured side - catalog side| over the whole sides seen (m)
float32 fill_ratio                 # share of the face rectangle covered by inliers (0-1)
float32 rms_residual               # plane fit RMS (m)
uint32 n_points                    # points in the segment
uint32 n_inliers                   # plane inliers used
