"""Environment construction: ids, user registrations, seeding, and the one action rescaling."""

from drlzoo.envs.make import env_state, import_env_modules, load_env_state, make_env

__all__ = ["env_state", "import_env_modules", "load_env_state", "make_env"]
