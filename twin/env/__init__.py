"""Choosing and wrapping worlds: the world factory (a name to a world) and the Gymnasium environment."""
