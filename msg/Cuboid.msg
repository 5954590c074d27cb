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
# How the faces seen bound the box towards +x, -x, +y, -y, +z, -z of the box frame (box_bounds): where the box
# ends was measured (FACE, EDGE, FOLD), or its extent there is the catalog's (OCCLUDED, BORDER, UNSEEN).
uint8 BOUND_UNSEEN=0               # nothing of the box seen towards it
uint8 BOUND_EDGE=1                 # a true edge of a face: background farther behind
uint8 BOUND_FOLD=2                 # an edge onto a neighbouring face of the box
uint8 BOUND_OCCLUDED=3             # a face side hidden by something nearer: the box may go on behind it
uint8 BOUND_BORDER=4               # a face side cut by the image border
uint8 BOUND_FACE=5                 # a face plane fitted there
uint8[6] box_bounds
bool ambiguous                     # another face or orientation fits the measured sides nearly as well (whole fits)
float32 face_margin                # that margin: difference of the two hypotheses' worst relative side mismatch
bool decided                       # the face rests on evidence: this frame's sides told it apart, or face_from_track
bool face_from_track               # this frame's sides fit several faces; this instance's decided earlier pose picked it
bool dimensions_known              # false: class not in the catalog, only the face was measured
float32 dimension_error            # max |measured side - catalog side| over the whole sides seen (m)
float32 fill_ratio                 # share of the face rectangle covered by inliers (0-1)
float32 rms_residual               # plane fit RMS (m)
uint32 n_points                    # points in the segment
uint32 n_inliers                   # plane inliers used
