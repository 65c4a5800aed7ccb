"""PyBullet wrapper (DIRECT by default, GUI on request) and headless rendering. Imports core."""
