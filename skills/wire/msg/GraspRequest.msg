# Hand service (emdb_msgs): action is attach (object_name to the side's hand), release, or held (report only).
string side
string object_name
string action
