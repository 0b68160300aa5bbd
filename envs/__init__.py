"""armgym.envs: Gymnasium environments stepping the in-house dynamics.

Importing this package registers the ids below (string entry points: nothing heavy is imported
until an env is made)::

    gym.make("armgym/Reach-v0", robot="puma560")
    gym.make_vec("armgym/Reach-v0", num_envs=64, vectorization_mode="vector_entry_point")
"""

from gymnasium.envs.registration import register, registry

ENV_IDS = {
    "armgym/Reach-v0": ("armgym.envs.reach:ReachEnv", "armgym.envs.reach:ReachVectorEnv"),
    "armgym/Track-v0": ("armgym.envs.track:TrackEnv", "armgym.envs.track:TrackVectorEnv"),
    "armgym/Contact-v0": ("armgym.envs.contact:ContactEnv", "armgym.envs.contact:ContactVectorEnv"),
}

for _id, (_entry, _vector_entry) in ENV_IDS.items():
    if _id not in registry:
        register(id=_id, entry_point=_entry, vector_entry_point=_vector_entry)
