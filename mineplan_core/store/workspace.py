"""Each user's dashboard work in progress, kept so that it survives a reload, a lost
connection and a server restart (mixed into `Store`).

One row per user id (the signed-in user's id when served, the operating-system user
on `make run`), overwritten on every save. It is the user's own scratch, so saving it
needs no role and writes no audit row; what the dashboard puts in it is
`ui/workspace.py`'s business (the store keeps a JSON document and its digest).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import delete

from .models import WorkspaceRow, now
from .records import to_json_safe
from .store import StoreBase

#: longest user id the table holds (the `user_id` column)
MAX_USER_ID = 200


@dataclass(frozen=True)
class SavedWorkspace:
    """A user's saved work: the document, its digest and when it was saved (UTC)."""

    user_id: str
    data: dict
    digest: str
    saved_at: datetime


def workspace_digest(data: dict) -> str:
    """The content hash a save is compared by (equal work is not written again)."""
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def _key(user_id: str) -> str:
    key = str(user_id).strip().lower()
    if not key or len(key) > MAX_USER_ID:
        raise ValueError(f"workspace user id: must be 1 to {MAX_USER_ID} characters")
    return key


class WorkspaceStore(StoreBase):
    """save / load / clear one user's workspace."""

    def save_workspace(self, user_id: str, data: dict) -> SavedWorkspace:
        """Keep `data` as `user_id`'s work (replacing what was kept); what was saved."""
        data = to_json_safe(data)
        digest = workspace_digest(data)
        key = _key(user_id)
        with self._tx(write=True) as s:
            row = s.get(WorkspaceRow, key)
            if row is None:
                row = WorkspaceRow(user_id=key, data=data, digest=digest, saved_at=now())
                s.add(row)
            else:
                row.data, row.digest, row.saved_at = data, digest, now()
            s.flush()
            return SavedWorkspace(key, data, digest, row.saved_at)

    def load_workspace(self, user_id: str) -> SavedWorkspace | None:
        """`user_id`'s kept work, if any."""
        with self._tx() as s:
            row = s.get(WorkspaceRow, _key(user_id))
            if row is None:
                return None
            return SavedWorkspace(row.user_id, row.data, row.digest, row.saved_at)

    def clear_workspace(self, user_id: str) -> None:
        """Forget `user_id`'s kept work (the next visit starts on the bundled sample)."""
        with self._tx(write=True) as s:
            s.execute(delete(WorkspaceRow).where(WorkspaceRow.user_id == _key(user_id)))
