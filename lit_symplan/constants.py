"""Benchmark constants fixed by the paper (Sec. "Setup and Calibration"). One place only."""

N_WAYPOINTS = 64          # waypoints per trajectory
ROBOT_RADIUS = 0.03       # rho: the point-mass robot is a sphere of this radius
SPACING = 0.01            # the polyline is collision-checked at this arc-length spacing
WORKSPACE_LOW = -1.0      # workspace is the cube [-1, 1]^3
WORKSPACE_HIGH = 1.0
N_ENVS = 300              # environments 0..299
HELDOUT_START = 250       # environments from here on are held out
HELDOUT_ENVS = range(HELDOUT_START, N_ENVS)   # never trained on
TRAIN_ENVS = range(0, HELDOUT_START)
N_SPHERES = 20            # obstacles per environment at the paper's clutter: spheres ...
N_BOXES = 20              # ... and oriented boxes
HELDOUT_PAIRS = 10        # start-goal pairs per held-out environment (500 problems)
# Sizes a run may ask for: far above anything the paper or a CPU study uses, low enough that a
# typo (an extra few zeros) is refused in one line instead of running for days or out of memory.
MAX_SAMPLES = 10_000      # samples per query (num_samples, --samples, --hybrid-samples)
MAX_STEPS = 10_000        # integration / denoising steps per sample (--steps, objective steps)
MAX_EPOCHS = 100_000      # --trainer.max_epochs (the paper's longest run is 300)
MAX_PAIRS = 10_000        # start-goal pairs per environment (--pairs; the protocol's is 10)
# clearances are reported up to the workspace's diagonal: a path in a scene without obstacles
# (sdf = +inf) reads this finite value, which no path among obstacles in the cube can exceed
MAX_CLEARANCE = (WORKSPACE_HIGH - WORKSPACE_LOW) * 3 ** 0.5
FRAME_MIN_LENGTH = 1e-6   # below this |g - s| a query has no frame
from .presets import CONFIG_DIR  # noqa: E402,F401  (the packaged YAML presets; one definition)
