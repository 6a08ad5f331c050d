//! A tiny little-endian byte codec for plain-data snapshots.

/// Appends to a byte buffer; optionally records where each 8-byte number starts (for the
/// tests and seeds that corrupt one field at a time, `Arrest::numeric_fields`).
pub struct Writer<'a> {
    out: &'a mut Vec<u8>,
    fields: Option<&'a mut Vec<usize>>,
}

impl<'a> Writer<'a> {
    pub fn new(out: &'a mut Vec<u8>) -> Self {
        Writer { out, fields: None }
    }
    pub fn recording(out: &'a mut Vec<u8>, fields: &'a mut Vec<usize>) -> Self {
        Writer {
            out,
            fields: Some(fields),
        }
    }
    fn mark(&mut self) {
        if let Some(f) = self.fields.as_mut() {
            f.push(self.out.len());
        }
    }
    pub fn f64(&mut self, x: f64) {
        self.mark();
        self.out.extend_from_slice(&x.to_le_bytes());
    }
    pub fn f64s(&mut self, xs: &[f64]) {
        for &x in xs {
            self.f64(x);
        }
    }
    pub fn u64(&mut self, x: u64) {
        self.mark();
        self.out.extend_from_slice(&x.to_le_bytes());
    }
    pub fn u8(&mut self, x: u8) {
        self.out.push(x);
    }
}

pub struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Reader { bytes, pos: 0 }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if n > self.bytes.len() - self.pos {
            return Err(format!(
                "snapshot truncated: need {} bytes at offset {}, have {}",
                n,
                self.pos,
                self.bytes.len()
            ));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub fn f64(&mut self) -> Result<f64, String> {
        let mut b = [0u8; 8];
        b.copy_from_slice(self.take(8)?);
        Ok(f64::from_le_bytes(b))
    }
    pub fn f64s<const N: usize>(&mut self) -> Result<[f64; N], String> {
        let mut out = [0.0; N];
        for x in out.iter_mut() {
            *x = self.f64()?;
        }
        Ok(out)
    }
    pub fn u64(&mut self) -> Result<u64, String> {
        let mut b = [0u8; 8];
        b.copy_from_slice(self.take(8)?);
        Ok(u64::from_le_bytes(b))
    }
    pub fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    pub fn finish(&self) -> Result<(), String> {
        if self.pos == self.bytes.len() {
            Ok(())
        } else {
            Err(format!(
                "snapshot has {} trailing bytes",
                self.bytes.len() - self.pos
            ))
        }
    }
}
