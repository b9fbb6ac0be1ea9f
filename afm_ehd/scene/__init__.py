"""The scene: what is simulated (probe, liquid, wall, motion, surface forces)."""
from .bodies import BluntedCone, Fluid, Sphere
from .cantilever import Cantilever
from .motion import Approach, MeasuredMotion, Oscillation, Recession
from .scene import ModelValidityWarning, Scene, SceneDescription
from .validity import AccuracyWarning
from .walls import ElasticBilayer, ElasticHalfSpace, ElasticLayer, RigidWall

__all__ = ["Sphere", "BluntedCone", "Fluid", "RigidWall", "ElasticHalfSpace", "ElasticLayer", "ElasticBilayer", "Oscillation", "Approach",
           "Recession", "MeasuredMotion", "Cantilever", "Scene", "SceneDescription", "ModelValidityWarning",
           "AccuracyWarning"]
