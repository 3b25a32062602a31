"""The named choices of the model and its commands, in one place (no JAX import: the command's
parser reads them for ``--help`` and its ``choices``).

The library validates against these tables and the command line offers them, so a choice is
added here once."""

CONTACT_LAWS = ("hertz", "ehl")  # bearing.contact_law: dry Hertz, or Hertz with the EHL film
EHL_TABLE_NAMES = ("coarse", "fine")  # bearing.ehl_table (jaxrotor.params.EHL_TABLES)
DEFECT_PROFILES = ("rectangular", "smooth")  # defect.profile
DEFECT_KINDS = ("inner", "outer", "ball")  # defect.kind
BEARINGS = ("A", "B")  # defect.bearing
FILM_MODELS = ("pi", "full")  # damper.film
SFD_LOCATIONS = ("none", "A", "B")  # damper.location
DAMPER_LOCATIONS = SFD_LOCATIONS[1:]  # a design needs a damper
INITIAL_STATES = ("equilibrium", "rest")  # a run's start by name (or a state array)
OBJECTIVE_QUANTITIES = ("displacement", "acceleration")  # of a fault-line objective
SPEED_COMBINATIONS = ("mean", "max")  # of an objective over several speeds
SPEED_UNITS = ("rad/s", "rpm")  # of a Campbell diagram's axes
