"""Physical constants (CODATA 2018 exact SI values, via scipy.constants)."""
from scipy import constants as _c

BOLTZMANN = _c.k  #: Boltzmann constant [J/K]
ELEMENTARY_CHARGE = _c.e  #: elementary charge [C]
VACUUM_PERMITTIVITY = _c.epsilon_0  #: vacuum permittivity [F/m]
AVOGADRO = _c.N_A  #: Avogadro constant [1/mol]
