//! The stdio transport: LSP frames read from stdin and written to stdout on threads of their
//! own. Unlike the scaffold's own, the reader survives a malformed frame (bad JSON, a bad
//! header): it hands the server a [`MALFORMED`] notification with the reason and reads on.

use std::io::{self, BufReader, Write};
use std::thread;

use crossbeam_channel::{bounded, Receiver, Sender};
use lsp_server::{Connection, Message, Notification};

/// The method of the notification the reader sends the server for a frame it cannot read.
pub const MALFORMED: &str = "$/apo/malformedMessage";

/// The reader and writer threads; join them after the server has returned.
pub struct IoThreads {
    writer: thread::JoinHandle<io::Result<()>>,
}

impl IoThreads {
    /// Waits until everything sent has been written (the connection must be dropped first).
    /// The reader is not waited for: it ends at the end of input or after `exit`, and a client
    /// that keeps stdin open must not keep the process alive.
    pub fn join(self) -> io::Result<()> {
        match self.writer.join() {
            Ok(result) => result,
            Err(_) => Err(io::Error::other("the writer thread panicked")),
        }
    }
}

/// A connection over this process's stdin and stdout.
pub fn stdio() -> (Connection, IoThreads) {
    let (to_client, outgoing) = bounded::<Message>(0);
    let writer = thread::spawn(move || write_all(outgoing));
    let (incoming, from_client) = bounded::<Message>(0);
    thread::spawn(move || {
        read_all(&mut BufReader::new(io::stdin().lock()), &incoming);
    });
    (
        Connection {
            sender: to_client,
            receiver: from_client,
        },
        IoThreads { writer },
    )
}

fn write_all(outgoing: Receiver<Message>) -> io::Result<()> {
    let mut stdout = io::stdout().lock();
    for message in outgoing {
        message.write(&mut stdout)?;
        stdout.flush()?;
    }
    Ok(())
}

/// Reads frames until the end of input, `exit`, or a failure to read at all.
pub fn read_all(input: &mut dyn io::BufRead, incoming: &Sender<Message>) {
    loop {
        let message = match Message::read(&mut BoxedRead(input)) {
            Ok(Some(message)) => message,
            Ok(None) => return,
            Err(error) if error.kind() == io::ErrorKind::InvalidData => {
                Message::Notification(Notification::new(MALFORMED.to_string(), error.to_string()))
            }
            Err(_) => return,
        };
        let is_exit = matches!(&message, Message::Notification(n) if n.method == "exit");
        if incoming.send(message).is_err() || is_exit {
            return;
        }
    }
}

/// `Message::read` takes `impl BufRead`; this passes a `dyn BufRead` through.
struct BoxedRead<'a>(&'a mut dyn io::BufRead);

impl io::Read for BoxedRead<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.0.read(buf)
    }
}

impl io::BufRead for BoxedRead<'_> {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        self.0.fill_buf()
    }
    fn consume(&mut self, amount: usize) {
        self.0.consume(amount)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(body: &str) -> String {
        format!("Content-Length: {}\r\n\r\n{body}", body.len())
    }

    #[test]
    fn a_malformed_frame_is_reported_and_reading_goes_on() {
        let input = format!(
            "{}{}{}",
            frame("{not json"),
            frame(r#"{"jsonrpc":"2.0","method":"initialized","params":{}}"#),
            frame(r#"{"jsonrpc":"2.0","method":"exit"}"#),
        );
        let (sender, receiver) = crossbeam_channel::unbounded();
        read_all(&mut io::Cursor::new(input.into_bytes()), &sender);
        let methods: Vec<String> = receiver
            .try_iter()
            .map(|message| match message {
                Message::Notification(n) => n.method,
                other => format!("{other:?}"),
            })
            .collect();
        assert_eq!(methods, [MALFORMED, "initialized", "exit"]);
    }
}
