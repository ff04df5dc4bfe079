"""The robot agent: one robot's mid-level executive and low-level skills."""
