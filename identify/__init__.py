"""vsensor.identify: from data to virtual-sensor observers."""
