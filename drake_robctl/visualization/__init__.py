"""Pictures: Meshcat HTML animations and rendered block-scheme diagrams."""
