"""lwl2_ros: live humanoid puppeteering from human motion capture by LWL² (Choi, Pan, Kim, RSS 2020).

Importing the package imports nothing heavy; use the subpackages (`lwl2_ros.core`, ...).

It switches onnxruntime's telemetry off before onnxruntime can load (`ORT_DISABLE_TELEMETRY=1`, read once when
onnxruntime initialises): otherwise every process that runs a model writes a device id and an event database under
`~/.cache/Microsoft/DeveloperTools/.onnxruntime/` and a session file in the temporary folder, and may upload events.
Child processes inherit the setting.
"""

import os as _os

_os.environ["ORT_DISABLE_TELEMETRY"] = "1"

__version__ = "0.1.0"
