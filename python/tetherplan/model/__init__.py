"""The robot: URDF and robot description, kinematics over the core, the
allowed-collision matrix, URDFs assembled from other packages' files."""
