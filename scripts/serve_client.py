# A client of `motif serve` using only Python's standard library (docs/serve.md):
#   [MOTIF_SERVE_URL=http://host:port] python3 scripts/serve_client.py traj.png "brush the hair" "move down" "move up"
import base64, json, sys, urllib.error, urllib.request

def score(image_path, task, motions, url="http://127.0.0.1:8080", token=None):
    with open(image_path, "rb") as f:
        body = {"task": task, "motions": motions, "image": base64.b64encode(f.read()).decode()}
    req = urllib.request.Request(url + "/v1/score", json.dumps(body).encode(), {"Content-Type": "application/json"})
    if token:
        req.add_header("Authorization", "Bearer " + token)
    try:
        with urllib.request.urlopen(req, timeout=600) as r:
            return [(x["motion"], x["p1"], x["decision"]) for x in json.load(r)["results"]]
    except urllib.error.HTTPError as e:  # 4xx/5xx: the server says why
        raise RuntimeError(json.load(e)["error"]) from None

if __name__ == "__main__":
    import os
    for motion, p1, decision in score(sys.argv[1], sys.argv[2], sys.argv[3:], os.environ.get("MOTIF_SERVE_URL", "http://127.0.0.1:8080")):
        print(f"{p1:.4f}  {decision}  {motion}")
