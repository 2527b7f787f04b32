"""Learn ground traversability for a legged robot from pybullet simulations."""

__version__ = "0.1.0"
