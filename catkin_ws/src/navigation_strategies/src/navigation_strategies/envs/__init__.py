"""The practical as Gymnasium environments: ``import navigation_strategies.envs`` registers them.

==========================  ====================================================================
``navstrat/Gating-v0``      the tutorial's decision problem: observe the state (walls left, front,
                            right, radar slice), choose the wall follower (0) or the guidance (1)
                            for one decision interval (:class:`~.gating.GatingEnv`)
``navstrat/Wheels-v0``      below the strategies: laser, radar and bumpers in, wheel speeds out,
                            one 10 Hz tick per step (:class:`~.wheels.WheelsEnv`)
==========================  ====================================================================

Both have a native vector version on the batched engine (:mod:`.vector`):
``gymnasium.make_vec(id, num_envs=K, vectorization_mode="vector_entry_point")``.

Both run the headless runner's simulator, strategies, trial logic and timing models
(:mod:`navigation_strategies.engine.run`). Only gymnasium is imported here; the
environments' modules load when ``gymnasium.make`` builds one, and rendering imports its
drawing libraries only when a frame is asked for.
"""

from __future__ import annotations

from navigation_strategies.core.contract import GATING_ENV_ID, WHEELS_ENV_ID, install_hint

try:
    import gymnasium
except ImportError as err:  # the pip install without the extra
    msg = f'{GATING_ENV_ID} and {WHEELS_ENV_ID} need gymnasium: {install_hint("gym")}'
    raise ImportError(msg) from err
_ENTRY_POINTS = {
    GATING_ENV_ID: ('navigation_strategies.envs.gating:GatingEnv', 'navigation_strategies.envs.vector:gating_vector_env'),
    WHEELS_ENV_ID: ('navigation_strategies.envs.wheels:WheelsEnv', 'navigation_strategies.envs.vector:wheels_vector_env'),
}


def register() -> None:
    """Registers the environments (once: importing this package calls it), with their native vector versions
    (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, :mod:`.vector`)."""
    for env_id, (entry_point, vector_entry_point) in _ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, vector_entry_point=vector_entry_point)


register()

__all__ = ['GATING_ENV_ID', 'WHEELS_ENV_ID', 'register']
