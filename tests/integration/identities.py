"""DDS Security identities the tests need and a run must never have, made with openssl the way
deploy/security/make-keys.sh makes the run's (EC prime256v1 keys, ECDSA SHA-256 certificates,
clear-signed S/MIME documents):
  - member(): an identity signed by the run's own CA, with a permissions document of the test's
    choosing (e.g. an intruder that may read every topic), in a directory of its own that holds
    the run's public CA certificates and governance beside it (UAV_SECURITY_DIR for a probe);
  - foreign(): a whole set from another CA: its CA, one identity, its governance and its
    permissions, all valid in themselves, none signed by the run's CA."""
import os
import shutil
import subprocess

CERT_DAYS = 7300
NOT_BEFORE, NOT_AFTER = "2020-01-01T00:00:00", "2040-01-01T00:00:00"
DOMAIN_MIN, DOMAIN_MAX = 0, 232


def openssl(*args):
    p = subprocess.run(["openssl", *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True)
    if p.returncode != 0:
        raise AssertionError("openssl %s failed:\n%s" % (args[0], p.stdout))


def new_key(path):
    """An EC prime256v1 private key, readable by its owner only."""
    old = os.umask(0o077)
    try:
        openssl("genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                "-out", path)
    finally:
        os.umask(old)


def new_ca(directory, subject):
    """A self-signed CA, laid out as make-keys.sh lays out the run's: directory/ca/identity_ca.pem
    and permissions_ca.pem, its key apart in directory/ca-private/ca_key.pem."""
    ca_dir, private = os.path.join(directory, "ca"), os.path.join(directory, "ca-private")
    os.makedirs(ca_dir, exist_ok=True)
    os.makedirs(private, mode=0o700, exist_ok=True)
    key, cert = os.path.join(private, "ca_key.pem"), os.path.join(ca_dir, "identity_ca.pem")
    new_key(key)
    openssl("req", "-new", "-x509", "-sha256", "-key", key, "-days", str(CERT_DAYS),
            "-subj", subject, "-addext", "basicConstraints=critical,CA:TRUE",
            "-addext", "keyUsage=critical,keyCertSign,cRLSign,digitalSignature", "-out", cert)
    shutil.copyfile(cert, os.path.join(ca_dir, "permissions_ca.pem"))
    return key, cert


def new_identity(directory, name, ca_cert, ca_key):
    """directory/key.pem and directory/cert.pem for CN=name, signed by the CA."""
    os.makedirs(directory, exist_ok=True)
    key, csr = os.path.join(directory, "key.pem"), os.path.join(directory, "request.csr")
    ext = os.path.join(directory, "cert.ext")
    new_key(key)
    openssl("req", "-new", "-sha256", "-key", key, "-subj", "/CN=" + name, "-out", csr)
    with open(ext, "w") as f:
        f.write("basicConstraints=critical,CA:FALSE\n"
                "keyUsage=critical,digitalSignature,keyAgreement\n")
    openssl("x509", "-req", "-sha256", "-in", csr, "-CA", ca_cert, "-CAkey", ca_key,
            "-set_serial", "0x" + os.urandom(8).hex(), "-days", str(CERT_DAYS), "-extfile", ext,
            "-out", os.path.join(directory, "cert.pem"))
    os.remove(csr)
    os.remove(ext)


def sign(xml, p7s, ca_cert, ca_key):
    """Clear-signed S/MIME (text/plain), the form Fast DDS verifies."""
    openssl("smime", "-sign", "-text", "-in", xml, "-out", p7s, "-signer", ca_cert,
            "-inkey", ca_key)


def _rule(element, topics):
    if not topics:
        return ""
    lines = ["        <%s>" % element, "          <topics>"]
    lines += ["            <topic>%s</topic>" % t for t in topics]
    lines += ["          </topics>", "          <partitions>",
              "            <partition>*</partition>", "          </partitions>",
              "        </%s>" % element]
    return "\n".join(lines) + "\n"


def permissions_xml(name, publish, subscribe):
    """The grant make-keys.sh writes: CN=name may publish and subscribe these topics."""
    return ("""<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="%s_permissions">
      <subject_name>CN=%s</subject_name>
      <validity>
        <not_before>%s</not_before>
        <not_after>%s</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>%d</min><max>%d</max></id_range>
        </domains>
%s%s      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
""" % (name, name, NOT_BEFORE, NOT_AFTER, DOMAIN_MIN, DOMAIN_MAX, _rule("publish", publish),
       _rule("subscribe", subscribe)))


def _write_permissions(directory, name, publish, subscribe, ca_cert, ca_key):
    xml = os.path.join(directory, "permissions.xml")
    with open(xml, "w") as f:
        f.write(permissions_xml(name, publish, subscribe))
    sign(xml, os.path.join(directory, "permissions.p7s"), ca_cert, ca_key)


def member(keys, ca_key, out, name, publish=(), subscribe=("*",)):
    """An identity CN=name of the run whose keys (make-keys.sh) are in `keys`, signed with the
    run's CA key `ca_key`, in `out` (a directory of its own, usable as UAV_SECURITY_DIR): the
    run's key directory keeps only the run's identities."""
    os.makedirs(os.path.join(out, "ca"), exist_ok=True)
    for f in ("ca/identity_ca.pem", "ca/permissions_ca.pem", "governance.p7s"):
        shutil.copyfile(os.path.join(keys, f), os.path.join(out, f))
    ca_cert = os.path.join(keys, "ca", "identity_ca.pem")
    new_identity(os.path.join(out, name), name, ca_cert, ca_key)
    _write_permissions(os.path.join(out, name), name, list(publish), list(subscribe), ca_cert,
                       ca_key)
    return out


def foreign(keys, out, name, publish=(), subscribe=("*",)):
    """A CA of its own in `out` with one identity CN=name and the run's governance (from
    `keys`) and permissions for it, all signed by that CA: a participant that believes it is
    name, which the run's services must refuse."""
    ca_key, ca_cert = new_ca(out, "/O=elsewhere/CN=foreign CA")
    new_identity(os.path.join(out, name), name, ca_cert, ca_key)
    sign(os.path.join(keys, "governance.xml"), os.path.join(out, "governance.p7s"), ca_cert,
         ca_key)
    _write_permissions(os.path.join(out, name), name, list(publish), list(subscribe), ca_cert,
                       ca_key)
    return out
