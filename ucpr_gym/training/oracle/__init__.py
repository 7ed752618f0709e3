"""The oracle student: a residual distilled from the privileged oracle (teacher-student DAgger)."""
