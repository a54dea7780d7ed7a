"""reference_periods: a crossing's healthy reference period (the comparator's history mode)

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-20 13:00:00.000000
"""
from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op


revision: str = '0003'
down_revision: str | None = '0002'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table('reference_periods',
    sa.Column('crossing_id', sa.String(length=64), nullable=False),
    sa.Column('start_ns', sa.BigInteger(), nullable=False),
    sa.Column('end_ns', sa.BigInteger(), nullable=False),
    sa.Column('set_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['crossing_id'], ['crossings.id'], name=op.f('fk_reference_periods_crossing_id_crossings'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('crossing_id', name=op.f('pk_reference_periods'))
    )


def downgrade() -> None:
    op.drop_table('reference_periods')
