"""`rafcon.core.storage`: reading and writing state machine folders."""
