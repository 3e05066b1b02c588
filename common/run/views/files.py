"""The names of a run folder's view files, apart from the code that draws them (which loads
torch, MuJoCo's renderer and matplotlib), so that a process that only names them starts fast."""

POLICIES_FILE = "policies.npz"
GIF_FILE = "episodes.gif"
TRACKING_FILE = "tracking.png"
FEATURES_FILE = "features.png"
