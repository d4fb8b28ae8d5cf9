"""How a system is flown: the system description, FMU instances by name, the fixed-step master."""
