"""Tasks: each a TeleCoopEnv subclass that adds props, goals, reward and termination."""
