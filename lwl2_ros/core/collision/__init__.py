"""Self-collision geometry: capsules and the distance between them, the exact-geometry checkers (coal and
python-fcl), the pair filter, capsule-based resolution and motion bounds."""
