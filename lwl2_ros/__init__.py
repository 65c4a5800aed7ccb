"""lwl2_ros: live humanoid puppeteering from human motion capture by LWL² (Choi, Pan, Kim, RSS 2020).

Importing the package imports nothing heavy; use the subpackages (`lwl2_ros.core`, ...).
"""

__version__ = "0.1.0"
