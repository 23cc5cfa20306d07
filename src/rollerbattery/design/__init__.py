"""Design of the vibration absorbers: objectives on frequency-response curves and tuning problems."""
