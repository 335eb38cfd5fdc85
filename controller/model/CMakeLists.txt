# Owned by the controller/model module; filled in by its implementation.
