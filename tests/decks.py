"""Small decks built from the shared packages, for tests of both solvers."""
import numpy as np

from buffet.aero.admittance import DavenportAdmittance
from buffet.aero.deck import DeckAerodynamics
from buffet.aero.static import StaticCoefficients
from buffet.aero.theodorsen import TheodorsenFlatPlate

B_FLAT_PLATE = 31.0


def flat_plate_deck(admittance=None, derivatives=None):
    """The IABSE step 1.1a deck: Theodorsen flat plate, CL' = 2 pi, CM' = pi / 2, no drag."""
    static = StaticCoefficients.linear(B=B_FLAT_PLATE, CD=0.0, CL=0.0, CM=0.0, KD=0.0, KL=2 * np.pi, KM=np.pi / 2,
                                       drag_reference=B_FLAT_PLATE, lift_reference=B_FLAT_PLATE,
                                       moment_reference=B_FLAT_PLATE)
    return DeckAerodynamics(B_FLAT_PLATE, 4.0, 1.22, static, derivatives or TheodorsenFlatPlate(),
                            admittance or DavenportAdmittance())
