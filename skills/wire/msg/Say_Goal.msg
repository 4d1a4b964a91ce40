# The robot's speech action (emdb_msgs/action/Say, on /tts): a stand-in for PAL's pal_interaction_msgs Tts action,
# keeping its raw text and language fields (PAL's ROS 2 definition was not checked here; its CDR may differ).
string text
string lang_id
