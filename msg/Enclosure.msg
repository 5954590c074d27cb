# An enclosure of the EnclosureMap registry, fused over many sightings. Pose in the map frame; box frame as in
# Cuboid.msg (of the symmetric equivalents: z most up, x most along map +x, then kept from sighting to sighting).
uint32 id                          # registry id, never reused
string class_name
geometry_msgs/PoseWithCovariance pose   # box centre in map; covariance row-major (x y z rx ry rz) of the fused pose
geometry_msgs/Vector3 dimensions   # catalog [x, y, z] (m)
uint32 times_seen                  # cuboid observations fused
time first_seen
time last_seen
bool confirmed                     # seen at least ~confirm_sightings times (tentative ones expire)
string most_seen_face              # "+x" ... "-z": the face the robot saw most (default of the inspection path)
