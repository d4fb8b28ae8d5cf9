"""What to fly: scenario files (schema), command profiles (profiles), the scenario reference."""
