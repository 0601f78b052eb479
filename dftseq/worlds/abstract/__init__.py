"""worlds/abstract."""
