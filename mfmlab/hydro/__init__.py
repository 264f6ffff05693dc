"""Hydrodynamics of the 1:27 barge model: scaling, hydrostatics, decay, RAO, waves, MOSES, bilge keels."""
