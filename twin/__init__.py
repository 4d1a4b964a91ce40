"""The fruit-shop worlds and the experiment: ``world`` (task rules, discrete world), ``sim`` (PyBullet twin),
``env`` (world factory, Gymnasium env), ``experiment`` (runs, analysis, figures, reproduce) and ``cli`` (``emdb``).

Importing it has no side effects; see ``docs/design.md``.
"""
