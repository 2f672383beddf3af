"""Revocable browser sessions, token scopes, and the digest of the request an Idempotency-Key was sent with.

Revision ID: 0003
Revises: 0002

Nothing here rebuilds a table: SQLite rebuilds by dropping the old table, and with foreign keys on that
drop cascades to every submission's files and results.  So the key's unique constraint of 0001 stays, and
the key is stored scoped to its student instead (server/api/submissions.py).
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"


def upgrade() -> None:
    op.create_table(
        "browser_sessions",
        sa.Column("id", sa.Integer, primary_key=True),
        sa.Column("digest", sa.String(64), nullable=False, unique=True),
        sa.Column("kind", sa.String(20), nullable=False),
        sa.Column("student", sa.String(200), nullable=True, index=True),
        sa.Column("token_id", sa.Integer, sa.ForeignKey("tokens.id"), nullable=True, index=True),
        sa.Column("created_at", sa.DateTime, nullable=False),
        sa.Column("expires_at", sa.DateTime, nullable=False),
        sa.Column("ended_at", sa.DateTime, nullable=True),
    )
    op.add_column("tokens", sa.Column("scope", sa.String(1000), nullable=False, server_default="all"))
    # LMS tokens read every submission until now; from here on one reads only what it submitted.
    op.execute("UPDATE tokens SET scope = 'own' WHERE role = 'lms'")
    op.add_column("submissions", sa.Column("request_digest", sa.String(64), nullable=True))
    op.create_index("uq_submissions_session_key", "submissions", ["idempotency_key"], unique=True,
                    sqlite_where=sa.text("token_id IS NULL"), postgresql_where=sa.text("token_id IS NULL"))


def downgrade() -> None:
    op.drop_index("uq_submissions_session_key", "submissions")
    op.drop_column("submissions", "request_digest")  # SQLite 3.35+ drops a column in place (no rebuild)
    op.drop_column("tokens", "scope")
    op.drop_table("browser_sessions")
