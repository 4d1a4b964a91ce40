# The setup's fake scale (emdb_msgs): load-cell mass and whether it is weighing something.
std_msgs/Header header
float64 mass_kg
bool active
