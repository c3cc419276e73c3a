"""slgp.Env as a Gymnasium environment, registered as "slgp/Maze-v0" when
gymnasium happens to be installed (slgp itself does not need it):

    import gymnasium, slgp
    env = gymnasium.make("slgp/Maze-v0", maze="four-doors")
"""


MazeEnv = None


def register():
    """Registers slgp/Maze-v0 with gymnasium when it is importable; returns whether it did."""
    global MazeEnv
    try:
        import gymnasium
    except ImportError:
        return False
    from ._slgp import Env  # noqa: F401
    import numpy as np

    class _MazeEnv(gymnasium.Env):
        metadata = {"render_modes": []}

        def __init__(self, maze=None, max_steps=None, seed=0):
            self.env = Env(maze, max_steps=max_steps, seed=seed)
            low, high = self.env.observation_bounds
            self.observation_space = gymnasium.spaces.Box(np.array(low, np.float32), np.array(high, np.float32),
                                                          dtype=np.float32)
            self.action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

        def reset(self, *, seed=None, options=None):
            return self.env.reset(seed=seed, options=options)

        def step(self, action):
            return self.env.step(action)

    MazeEnv = _MazeEnv
    if "slgp/Maze-v0" not in gymnasium.envs.registry:
        gymnasium.register(id="slgp/Maze-v0", entry_point="slgp.gym:MazeEnv")
    return True
