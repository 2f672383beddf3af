"""The start of a webhook receiver's answer, kept beside its status code for the delivery log.

Revision ID: 0005
Revises: 0004
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0005"
down_revision = "0004"


def upgrade() -> None:
    op.add_column("webhook_deliveries", sa.Column("response_excerpt", sa.String(300), nullable=True))


def downgrade() -> None:
    op.drop_column("webhook_deliveries", "response_excerpt")
