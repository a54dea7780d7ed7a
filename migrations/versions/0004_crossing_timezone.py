"""crossings.timezone: the IANA time zone whose days the per-day indicators count (default UTC)

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-21 16:40:00.000000
"""
from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op


revision: str = '0004'
down_revision: str | None = '0003'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # batch mode: SQLite cannot alter a table in place; crossings registered before keep UTC days
    with op.batch_alter_table('crossings') as batch:
        batch.add_column(sa.Column('timezone', sa.String(length=64), server_default='UTC', nullable=False))


def downgrade() -> None:
    with op.batch_alter_table('crossings') as batch:
        batch.drop_column('timezone')
