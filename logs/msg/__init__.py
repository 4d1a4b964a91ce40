"""The project's ROS 2 message definitions (``*.msg``), shipped as package data and registered by ``logs.types``."""
