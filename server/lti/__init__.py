"""LTI 1.3 with LTI Advantage: registrations, verified launches, grades to the gradebook (AGS), the
course roster (NRPS) and Deep Linking; the tool's keys.  ``routes`` and ``api`` are the HTTP side."""
