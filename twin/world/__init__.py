"""The fruit-shop task without physics: task rules, percept, curriculum, the discrete-event world, the scripted expert.

The lowest layer of ``twin``: it imports nothing of ``twin`` but ``twin.errors``.
"""
