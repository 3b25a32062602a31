"""The named choices of the model and its commands, in one place (no JAX import: the command's
parser reads them for ``--help`` and its ``choices``).

The library validates against these tables and the command line offers them, so a choice is
added here once."""

CONTACT_LAWS = ("hertz", "ehl")  # bearing.contact_law: dry Hertz, or Hertz with the EHL film
EHL_TABLE_NAMES = ("coarse", "fine")  # bearing.ehl_table (jaxrotor.model.contact.EHL_TABLES)
DEFECT_PROFILES = ("rectangular", "smooth")  # defect.profile
DEFECT_KINDS = ("inner", "outer", "ball")  # defect.kind
# a defect's angle at phi = 0 [rad] when none is given (each kind's, jaxrotor.model.defects): the
# outer race's straight down, under gravity's load
DEFECT_INITIAL_ANGLES = {"inner": 0.0, "outer": -0.5 * 3.141592653589793, "ball": 0.0}
BEARINGS = ("A", "B")  # defect.bearing
FILM_MODELS = ("pi", "full")  # damper.film
SFD_LOCATIONS = ("none", "A", "B")  # damper.location
DAMPER_LOCATIONS = SFD_LOCATIONS[1:]  # a design needs a damper
INITIAL_STATES = ("equilibrium", "rest")  # a run's start by name (or a state array)
OBJECTIVE_QUANTITIES = ("displacement", "acceleration")  # of a fault-line objective
SPEED_COMBINATIONS = ("mean", "max")  # of an objective over several speeds
SPEED_UNITS = ("rad/s", "rpm")  # of a Campbell diagram's axes
TRANSIENT_RULES = ("settled", "paper")  # a run's transient (jaxrotor.linear.settling)


class ProtocolDefaults:
    """The paper's protocol (Sec. 2.4), the one set of defaults of every run: the library's
    functions and the command's flags read them here."""

    dt = 1e-5  # RK4 step [s]
    transient_periods = 500  # shaft periods discarded before the record (the paper's)
    transient = (
        "settled"  # the commands' transient rule (jaxrotor.linear.settling); "paper": 500 periods
    )
    record_seconds = 1.0  # recorded time [s]
    sample_rate = 10_000.0  # output rate [Hz]
    initial_state = "equilibrium"  # at rest at the static equilibrium


PROTOCOL = ProtocolDefaults()
