"""`rafcon.core`: states, state elements, the state machine, the execution engine and the global variable
manager, as scripts see them."""
