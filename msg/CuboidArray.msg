std_msgs/Header header             # stamp and frame of the input cloud (or the map frame)
Cuboid[] cuboids
