"""Adapters of the project's envs to other libraries' interfaces."""
