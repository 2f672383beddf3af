"""Token roles and the written forms of a scope: plain names the command line offers before the service loads."""

ROLES = ("instructor", "lms")
SCOPE_HELP = "all, own, or assignments:ID[,ID...]"
