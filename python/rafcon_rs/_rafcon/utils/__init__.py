"""`rafcon.utils`: RAFCON's logging helpers and constants."""
