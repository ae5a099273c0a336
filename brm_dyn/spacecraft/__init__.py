"""The spacecraft model shared by every room: layout of the bodies about B*, frames, rigid inertia (II.B.1), the Eq 15–18 transforms."""
