"""`rafcon.core.state_elements`: outcomes, data ports, scoped variables, transitions and data flows as
scripts see them: plain values describing the machine's elements (changing them changes nothing in the
machine; the container methods do)."""
