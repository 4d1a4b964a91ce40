"""The e-MDB cognitive architecture (the mind). Imports nothing from twin/, skills/ or logs/; no import side effects."""
