"""The scene: what is simulated (probe, liquid, wall, motion, surface forces)."""
from .bodies import Fluid, Sphere
from .motion import Approach, Oscillation, Recession
from .scene import ModelValidityWarning, Scene, SceneDescription
from .validity import AccuracyWarning
from .walls import ElasticHalfSpace, ElasticLayer, RigidWall

__all__ = ["Sphere", "Fluid", "RigidWall", "ElasticHalfSpace", "ElasticLayer", "Oscillation", "Approach",
           "Recession", "Scene", "SceneDescription", "ModelValidityWarning",
           "AccuracyWarning"]
