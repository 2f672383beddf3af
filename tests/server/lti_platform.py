"""A simulated LMS for the LTI tests: its own RSA keys and JWKS, the OIDC authorization endpoint (an
auto-posting form, as real platforms answer), the OAuth2 token endpoint (checking the tool's signed
client assertion against the tool's JWKS), line items and scores (AGS), memberships (NRPS) and the
Deep Linking return.  A real HTTP server (uvicorn) on loopback in a thread."""

from __future__ import annotations

import html
import json
import re
import secrets
import socket
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import httpx2
import jwt
import uvicorn
from cryptography.hazmat.primitives.asymmetric import rsa
from fastapi import FastAPI, Form, HTTPException, Request
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse

from ..waiting import wait_until

LTI = "https://purl.imsglobal.org/spec/lti/claim/"
CLIENT_ID = "shadergrade-tool"
DEPLOYMENT = "deployment-1"
LEARNER = "http://purl.imsglobal.org/vocab/lis/v2/membership#Learner"
INSTRUCTOR = "http://purl.imsglobal.org/vocab/lis/v2/membership#Instructor"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class User:
    """Someone who can launch: the claims the platform puts into their id_token."""

    sub: str
    name: str
    email: str
    roles: list[str]
    message_type: str = "LtiResourceLinkRequest"
    resource_link: str = "link-1"
    custom: dict[str, str] = field(default_factory=dict)


class Platform:
    """The simulated LMS; ``url`` is its issuer and base URL."""

    def __init__(self) -> None:
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.keys: dict[str, rsa.RSAPrivateKey] = {}
        self.kid = self.rotate()
        self.users: dict[str, User] = {}
        self.tool_jwks: dict[str, Any] = {"keys": []}
        self.tool_url = ""  # where "start" sends the browser (the tool's login initiation), for browser tests
        self.failing: set[str] = set()  # the userIds whose scores the gradebook refuses (503)
        self.lineitems: dict[str, dict[str, Any]] = {}
        self.scores: list[dict[str, Any]] = []
        self.score_refusals = 0
        self.tokens: dict[str, str] = {}  # access token -> its scopes
        self.members: list[dict[str, Any]] = []
        self.deep_link_returns: list[dict[str, Any]] = []
        self.lock = threading.Lock()
        self.server = uvicorn.Server(uvicorn.Config(self._app(), host="127.0.0.1", port=self.port,
                                                    log_level="warning", lifespan="off"))
        self.thread = threading.Thread(target=self.server.run, name="lti-platform", daemon=True)

    def start(self) -> Platform:
        self.thread.start()
        wait_until(lambda: self.server.started, "the simulated LMS starting",
                   abort=lambda: None if self.thread.is_alive() else "its thread ended")
        return self

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(30)

    # --- keys and tokens ------------------------------------------------------------------------------

    def rotate(self) -> str:
        """A new signing key (the old ones stay published); its kid."""
        kid = secrets.token_hex(6)
        self.keys[kid] = rsa.generate_private_key(public_exponent=65537, key_size=2048)
        self.kid = kid
        return kid

    def jwks(self) -> dict[str, Any]:
        return {"keys": [{**json.loads(jwt.algorithms.RSAAlgorithm.to_jwk(k.public_key())), "kid": kid,
                          "alg": "RS256", "use": "sig"} for kid, k in self.keys.items()]}

    def claims(self, user: User, nonce: str) -> dict[str, Any]:
        """The id_token claims of a launch of ``user``."""
        now = int(time.time())
        claims: dict[str, Any] = {
            "iss": self.url, "aud": CLIENT_ID, "azp": CLIENT_ID, "sub": user.sub, "iat": now, "exp": now + 300,
            "nonce": nonce, "name": user.name, "email": user.email,
            LTI + "message_type": user.message_type, LTI + "version": "1.3.0", LTI + "deployment_id": DEPLOYMENT,
            LTI + "target_link_uri": f"{self.tool_url}/lti/launch", LTI + "roles": user.roles,
            LTI + "context": {"id": "course-1", "title": "Computer Graphics"},
            LTI + "custom": user.custom,
        }
        if user.message_type == "LtiResourceLinkRequest":
            claims[LTI + "resource_link"] = {"id": user.resource_link, "title": "Exercise 4"}
            claims["https://purl.imsglobal.org/spec/lti-ags/claim/endpoint"] = {
                "scope": ["https://purl.imsglobal.org/spec/lti-ags/scope/lineitem",
                          "https://purl.imsglobal.org/spec/lti-ags/scope/score"],
                "lineitems": f"{self.url}/courses/1/lineitems"}
            claims["https://purl.imsglobal.org/spec/lti-nrps/claim/namesroleservice"] = {
                "context_memberships_url": f"{self.url}/courses/1/memberships", "service_versions": ["2.0"]}
        else:
            claims["https://purl.imsglobal.org/spec/lti-dl/claim/deep_linking_settings"] = {
                "deep_link_return_url": f"{self.url}/deep-link-return", "accept_types": ["ltiResourceLink"],
                "data": "opaque-platform-data"}
        return claims

    def sign(self, claims: dict[str, Any], key: rsa.RSAPrivateKey | None = None, kid: str | None = None) -> str:
        return jwt.encode(claims, key or self.keys[self.kid], algorithm="RS256", headers={"kid": kid or self.kid})

    def _bearer(self, request: Request, scope: str) -> None:
        token = request.headers.get("authorization", "").removeprefix("Bearer ")
        if scope not in self.tokens.get(token, "").split():
            raise HTTPException(401, f"an access token with scope {scope} is needed")

    # --- the HTTP side ---------------------------------------------------------------------------------

    def _app(self) -> FastAPI:
        app = FastAPI()

        @app.get("/jwks")
        def jwks() -> dict[str, Any]:
            return self.jwks()

        @app.get("/start")
        def start(login_hint: str) -> RedirectResponse:
            """A student clicking the tool's link in the course: third-party login initiation."""
            return RedirectResponse(f"{self.tool_url}/lti/login?iss={self.url}&client_id={CLIENT_ID}"
                                    f"&login_hint={login_hint}&target_link_uri={self.tool_url}/lti/launch"
                                    f"&lti_deployment_id={DEPLOYMENT}", status_code=302)

        @app.get("/auth")
        def auth(client_id: str, login_hint: str, nonce: str, state: str, redirect_uri: str,
                 response_type: str, response_mode: str, scope: str) -> HTMLResponse:
            if (client_id, response_type, response_mode, scope) != (CLIENT_ID, "id_token", "form_post", "openid"):
                raise HTTPException(400, "not an LTI authentication request")
            user = self.users[login_hint]
            token = self.sign(self.claims(user, nonce))
            return HTMLResponse(
                f'<!doctype html><form method="post" action="{html.escape(redirect_uri)}">'
                f'<input type="hidden" name="id_token" value="{token}">'
                f'<input type="hidden" name="state" value="{html.escape(state)}"></form>'
                "<script>document.forms[0].submit()</script>")

        @app.post("/token")
        def token(grant_type: str = Form(), client_assertion_type: str = Form(), client_assertion: str = Form(),
                  scope: str = Form()) -> dict[str, Any]:
            assert grant_type == "client_credentials"
            assert client_assertion_type == "urn:ietf:params:oauth:client-assertion-type:jwt-bearer"
            kid = jwt.get_unverified_header(client_assertion)["kid"]
            keys = {k["kid"]: k for k in self.tool_jwks["keys"]}
            if kid not in keys:
                raise HTTPException(401, f"unknown tool key {kid}")
            claims = jwt.decode(client_assertion, jwt.PyJWK(keys[kid]).key, algorithms=["RS256"],
                                audience=f"{self.url}/token", issuer=CLIENT_ID)
            assert claims["sub"] == CLIENT_ID
            access = secrets.token_urlsafe(16)
            self.tokens[access] = scope
            return {"access_token": access, "token_type": "Bearer", "expires_in": 3600, "scope": scope}

        @app.get("/courses/1/lineitems")
        def lineitems(request: Request, resource_link_id: str | None = None) -> JSONResponse:
            self._bearer(request, "https://purl.imsglobal.org/spec/lti-ags/scope/lineitem")
            items = [i for i in self.lineitems.values()
                     if resource_link_id is None or i.get("resourceLinkId") == resource_link_id]
            return JSONResponse(items, media_type="application/vnd.ims.lis.v2.lineitemcontainer+json")

        @app.post("/courses/1/lineitems")
        async def create_lineitem(request: Request) -> JSONResponse:
            self._bearer(request, "https://purl.imsglobal.org/spec/lti-ags/scope/lineitem")
            item = await request.json()
            item["id"] = f"{self.url}/courses/1/lineitems/{len(self.lineitems) + 1}"
            self.lineitems[item["id"]] = item
            return JSONResponse(item, status_code=201, media_type="application/vnd.ims.lis.v2.lineitem+json")

        @app.post("/courses/1/lineitems/{number}/scores")
        async def score(number: int, request: Request) -> JSONResponse:
            self._bearer(request, "https://purl.imsglobal.org/spec/lti-ags/scope/score")
            assert request.headers["content-type"] == "application/vnd.ims.lis.v1.score+json"
            body = await request.json()
            if body["userId"] in self.failing:
                with self.lock:
                    self.score_refusals += 1
                return JSONResponse({"error": "gradebook is down"}, status_code=503)
            with self.lock:
                self.scores.append({"lineitem": f"{self.url}/courses/1/lineitems/{number}", **body})
            return JSONResponse({}, status_code=200)

        @app.get("/courses/1/memberships")
        def memberships(request: Request, page: int = 1) -> JSONResponse:
            self._bearer(request, "https://purl.imsglobal.org/spec/lti-nrps/scope/contextmembership.readonly")
            half = len(self.members) // 2
            members = self.members[:half] if page == 1 else self.members[half:]
            headers = {"Link": f'<{self.url}/courses/1/memberships?page=2>; rel="next"'} if page == 1 else {}
            return JSONResponse({"id": "m", "context": {"id": "course-1"}, "members": members}, headers=headers,
                                media_type="application/vnd.ims.lti-nrps.v2.membershipcontainer+json")

        @app.post("/deep-link-return")
        def deep_link_return(JWT: str = Form()) -> HTMLResponse:
            kid = jwt.get_unverified_header(JWT)["kid"]
            key = jwt.PyJWK({k["kid"]: k for k in self.tool_jwks["keys"]}[kid]).key
            self.deep_link_returns.append(jwt.decode(JWT, key, algorithms=["RS256"], audience=self.url,
                                                     issuer=CLIENT_ID))
            return HTMLResponse("<!doctype html><h1 id='placed'>Placed in the course</h1>")

        return app

    def registration(self) -> dict[str, Any]:
        """The body of the tool's platform registration for this LMS."""
        return {"name": "Simulated LMS", "issuer": self.url, "client_id": CLIENT_ID, "auth_url": f"{self.url}/auth",
                "token_url": f"{self.url}/token", "jwks_url": f"{self.url}/jwks", "deployment_ids": [DEPLOYMENT]}

    def authorize(self, location: str) -> tuple[str, dict[str, str]]:
        """Follow the tool's redirect to the authorization endpoint like a browser: the form's action and fields."""
        page = httpx2.get(location, timeout=30)
        assert page.status_code == 200, page.text
        action = html.unescape(re.search(r'action="([^"]+)"', page.text).group(1))  # type: ignore[union-attr]
        fields = {n: html.unescape(v) for n, v in re.findall(r'name="(\w+)" value="([^"]*)"', page.text)}
        return action, fields
