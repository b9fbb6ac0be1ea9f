"""The scene: what is simulated (probe, liquid, wall, motion, surface forces, cantilever, slip)."""
from .bodies import BluntedCone, Fluid, Sphere
from .cantilever import Cantilever
from .motion import Approach, IndentationModulation, MeasuredMotion, Oscillation, Recession
from .scene import ModelValidityWarning, Scene, SceneDescription
from .slip import Slip
from .validity import AccuracyWarning
from .walls import ElasticBilayer, ElasticHalfSpace, ElasticLayer, RigidWall, ViscoelasticHalfSpace, ViscoelasticLayer

__all__ = ["Sphere", "BluntedCone", "Fluid", "RigidWall", "ElasticHalfSpace", "ElasticLayer", "ElasticBilayer",
           "ViscoelasticHalfSpace", "ViscoelasticLayer", "Oscillation", "Approach", "Recession", "MeasuredMotion",
           "IndentationModulation",
           "Cantilever", "Slip", "Scene", "SceneDescription", "ModelValidityWarning", "AccuracyWarning"]
