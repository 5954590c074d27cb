std_msgs/Header header             # frame_id = the map frame
Enclosure[] enclosures
