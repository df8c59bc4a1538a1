"""The watcher: plans every part saved into a CAD export folder, once per saved content."""
