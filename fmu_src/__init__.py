"""C sources of the vsensor FMUs (package data; see the README of each folder)."""
