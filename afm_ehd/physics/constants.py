"""Physical constants (CODATA 2018 exact SI values, via scipy.constants)."""
from scipy import constants as _c

BOLTZMANN = _c.k  #: Boltzmann constant [J/K]
ELEMENTARY_CHARGE = _c.e  #: elementary charge [C]
VACUUM_PERMITTIVITY = _c.epsilon_0  #: vacuum permittivity [F/m]
AVOGADRO = _c.N_A  #: Avogadro constant [1/mol]

#: the package's default temperature [K]: 25 C, the temperature the water values below are for
ROOM_TEMPERATURE = 298.15
#: relative permittivity of water at 25 C [-], the default of every electrostatic law and fit
WATER_PERMITTIVITY = 78.5
#: mass density of water [kg/m^3], the default fluid density (used only for the Womersley number)
WATER_DENSITY = 1000.0
