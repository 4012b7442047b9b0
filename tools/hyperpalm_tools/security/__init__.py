"""The secure robot link: a small CA, mutual-TLS zenoh configs and the robot's access control."""
