"""The mast task's model side: mast planners, cable-obstacle clearance, obstacle scenarios and the
scenario bank (pure numpy, no pybullet)."""
