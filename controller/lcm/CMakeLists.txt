# Owned by the controller/lcm module; filled in by its implementation.
